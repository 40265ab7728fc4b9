<!-- expect: invalid: The attribute 'corr' is required but missing -->
<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000104.2" seq="9" source="oas" outcome="not_found"/>
