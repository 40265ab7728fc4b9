<oas:OasRequest xmlns:oas="urn:hri:oas:1" stamp="1797000101" seq="17" source="supervisor" id="req-17" kind="learn" cue="gesture" object_type="cup" colour="blue">
  <description>This is my blue cup</description>
</oas:OasRequest>
