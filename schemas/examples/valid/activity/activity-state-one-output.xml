<activity:ActivityState xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" person="0">
  <output activity="wave" value="0" firing="false"/>
</activity:ActivityState>
