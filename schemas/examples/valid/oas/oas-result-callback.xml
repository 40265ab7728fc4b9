<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000104.2" seq="10" source="oas" corr="req-17" outcome="ambiguous" callback="true">
  <reason>I see 2 red cups</reason>
</oas:OasResult>
