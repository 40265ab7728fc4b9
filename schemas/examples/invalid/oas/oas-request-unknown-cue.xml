<!-- expect: invalid: enumeration -->
<oas:OasRequest xmlns:oas="urn:hri:oas:1" stamp="1797000101" seq="17" source="supervisor" id="req-17" kind="attend" cue="speech"/>
