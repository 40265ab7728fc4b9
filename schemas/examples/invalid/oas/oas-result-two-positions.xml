<!-- expect: invalid: This element is not expected -->
<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000104.2" seq="9" source="oas" corr="req-17" outcome="found" object="cup-2"><position x="1.64" y="0.48" z="0.76"/><position x="1.6" y="0.5" z="0.76"/></oas:OasResult>
