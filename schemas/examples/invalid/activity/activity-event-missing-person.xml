<!-- expect: invalid: The attribute 'person' is required but missing -->
<activity:ActivityEvent xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" activity="wave" phase="began" confidence="0.91"/>
