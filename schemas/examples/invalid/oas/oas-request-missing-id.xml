<!-- expect: invalid: The attribute 'id' is required but missing -->
<oas:OasRequest xmlns:oas="urn:hri:oas:1" stamp="1797000101" seq="17" source="supervisor" kind="learn" object_type="cup"/>
