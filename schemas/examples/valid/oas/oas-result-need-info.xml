<oas:OasResult xmlns:oas="urn:hri:oas:1" stamp="1797000100.5" seq="7" source="oas" corr="r-1" outcome="need_info"><reason>What colour is it?</reason></oas:OasResult>
