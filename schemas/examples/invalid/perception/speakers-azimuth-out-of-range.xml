<!-- expect: invalid: maxInclusive -->
<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="402" source="perception" frame="base"><speaker azimuth="4.0" confidence="0.88" voice="true"/></perception:Speakers>
