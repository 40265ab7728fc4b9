<!-- expect: invalid: not a valid value of the atomic type 'xs:boolean' -->
<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="402" source="perception" frame="base"><speaker azimuth="0.21" confidence="0.88" voice="yes"/></perception:Speakers>
