<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1797000100.53" seq="77" source="perception" frame="world">
  <person id="1" state="grounded" azimuth="-0.14" trusted="true" moving="false" last_seen="1797000100.53">
    <position x="1.09" y="-0.15" z="1.58"/>
  </person>
  <person id="3" state="memorized" azimuth="1.2" trusted="true" moving="false" last_seen="1797000094.2"/>
  <person id="4" state="reentered" azimuth="0.35" trusted="false" moving="true" last_seen="1797000099.9"/>
  <forgotten id="2"/>
</perception:Persons>
