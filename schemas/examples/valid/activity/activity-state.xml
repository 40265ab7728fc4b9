<activity:ActivityState xmlns:activity="urn:hri:activity:1" stamp="1797000100.5" seq="1204" source="activity" person="3" recognised="wave">
  <output activity="balance" value="0.03" firing="false"/>
  <output activity="bow" value="0.05" firing="false"/>
  <output activity="call" value="0.12" firing="false"/>
  <output activity="clap" value="0.02" firing="false"/>
  <output activity="flap" value="0.01" firing="false"/>
  <output activity="handshake" value="0.08" firing="false"/>
  <output activity="kick" value="0.0" firing="false"/>
  <output activity="manipulate" value="0.04" firing="false"/>
  <output activity="sit" value="0.02" firing="false"/>
  <output activity="walk" value="0.1" firing="false"/>
  <output activity="wave" value="0.91" firing="true"/>
</activity:ActivityState>
