<!-- expect: invalid: maxInclusive -->
<sensors:AudioChunk xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.48" seq="5020" source="sensors" sample_rate="16000" channels="9"><samples dtype="int16" shape="4 8" encoding="base64">AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAAA==</samples></sensors:AudioChunk>
