<!-- expect: invalid: enumeration -->
<activity:ActivityEvent xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" person="3" activity="wave" phase="started" confidence="0.91"/>
