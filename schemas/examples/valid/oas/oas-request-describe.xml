<oas:OasRequest xmlns:oas="urn:hri:oas:1" stamp="1797000109.5" seq="18" source="supervisor" id="req-18" kind="describe" episode="req-17" object_type="cup" colour="red" owner="Britta" relation="left of">
  <description>the left one</description>
</oas:OasRequest>
