<!-- expect: invalid: maxInclusive -->
<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000104.2" seq="9" source="oas" corr="req-17" outcome="found" object="cup-2" confidence="1.01"/>
