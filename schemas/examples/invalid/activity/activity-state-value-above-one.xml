<!-- expect: invalid: maxInclusive -->
<activity:ActivityState xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" person="3"><output activity="wave" value="1.07" firing="true"/></activity:ActivityState>
