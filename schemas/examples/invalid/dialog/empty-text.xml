<!-- expect: invalid: minLength -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="cli" id="a"><text></text></dialog:Utterance>
