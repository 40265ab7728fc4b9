<!-- expect: invalid: enumeration -->
<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="402" source="perception" frame="world"><speaker azimuth="0.21" confidence="0.88" voice="true" validation="maybe"/></perception:Speakers>
