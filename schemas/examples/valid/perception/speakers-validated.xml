<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="403" source="perception" frame="world">
  <speaker azimuth="-0.14" confidence="0.62" voice="true" person="1" validation="trusted"/>
  <speaker azimuth="1.4" confidence="0.3" voice="false" validation="pending"/>
  <speaker azimuth="0.6" confidence="0.5" voice="false" validation="untrusted"/>
</perception:Speakers>
