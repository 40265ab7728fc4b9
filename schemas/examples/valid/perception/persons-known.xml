<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1797000240.2" seq="120" source="perception" frame="world">
  <person id="5" state="grounded" azimuth="-0.12" trusted="false" moving="false" last_seen="1797000240.2" known="1">
    <position x="1.95" y="-0.23" z="1.55"/>
  </person>
  <person id="6" state="grounded" azimuth="0.31" trusted="false" moving="true" last_seen="1797000240.2"/>
</perception:Persons>
