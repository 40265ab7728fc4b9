<!-- expect: invalid: enumeration -->
<truth:ActivityLabel xmlns:truth="urn:hri:truth:1" stamp="1797000100.5" seq="88" source="sensors" person="1" activity="wave" phase="activity-ish"/>
