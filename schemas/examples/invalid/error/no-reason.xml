<!-- expect: invalid: Missing child element -->
<error:Error xmlns:error="urn:hri:error:1" stamp="1" seq="1" source="dialog" code="invalid" key="hri/biron/dialog/utterance"/>
