<!-- expect: invalid: This element is not expected -->
<activity:ActivityState xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" person="3">
  <output activity="activity_0" value="0.1" firing="false"/>
  <output activity="activity_1" value="0.1" firing="false"/>
  <output activity="activity_2" value="0.1" firing="false"/>
  <output activity="activity_3" value="0.1" firing="false"/>
  <output activity="activity_4" value="0.1" firing="false"/>
  <output activity="activity_5" value="0.1" firing="false"/>
  <output activity="activity_6" value="0.1" firing="false"/>
  <output activity="activity_7" value="0.1" firing="false"/>
  <output activity="activity_8" value="0.1" firing="false"/>
  <output activity="activity_9" value="0.1" firing="false"/>
  <output activity="activity_10" value="0.1" firing="false"/>
  <output activity="activity_11" value="0.1" firing="false"/>
  <output activity="activity_12" value="0.1" firing="false"/>
  <output activity="activity_13" value="0.1" firing="false"/>
  <output activity="activity_14" value="0.1" firing="false"/>
  <output activity="activity_15" value="0.1" firing="false"/>
  <output activity="activity_16" value="0.1" firing="false"/>
  <output activity="activity_17" value="0.1" firing="false"/>
  <output activity="activity_18" value="0.1" firing="false"/>
  <output activity="activity_19" value="0.1" firing="false"/>
  <output activity="activity_20" value="0.1" firing="false"/>
  <output activity="activity_21" value="0.1" firing="false"/>
  <output activity="activity_22" value="0.1" firing="false"/>
  <output activity="activity_23" value="0.1" firing="false"/>
  <output activity="activity_24" value="0.1" firing="false"/>
  <output activity="activity_25" value="0.1" firing="false"/>
  <output activity="activity_26" value="0.1" firing="false"/>
  <output activity="activity_27" value="0.1" firing="false"/>
  <output activity="activity_28" value="0.1" firing="false"/>
  <output activity="activity_29" value="0.1" firing="false"/>
  <output activity="activity_30" value="0.1" firing="false"/>
  <output activity="activity_31" value="0.1" firing="false"/>
  <output activity="activity_32" value="0.1" firing="false"/>
</activity:ActivityState>
