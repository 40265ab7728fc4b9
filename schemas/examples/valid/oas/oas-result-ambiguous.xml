<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000104.2" seq="9" source="oas" corr="req-17" outcome="ambiguous">
  <reason>two blue cups on the table: cup-2 (left), cup-5 (right)</reason>
</oas:OasResult>
