<!-- expect: invalid: enumeration -->
<error:Error xmlns:error="urn:hri:error:1" stamp="1" seq="1" source="dialog" code="oops" key="hri/biron/dialog/utterance"><reason>?</reason></error:Error>
