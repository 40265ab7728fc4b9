<!-- expect: invalid: The attribute 'frame' is required but missing -->
<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="402" source="perception"><speaker azimuth="0.21" confidence="0.88" voice="true"/></perception:Speakers>
