<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="402" source="perception" frame="base">
  <speaker azimuth="0.21" confidence="0.88" voice="true" person="3"/>
  <speaker azimuth="-1.35" confidence="0.4" voice="false"/>
</perception:Speakers>
