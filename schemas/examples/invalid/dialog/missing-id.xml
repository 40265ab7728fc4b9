<!-- expect: invalid: The attribute 'id' is required but missing -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="cli"><text>This is my blue cup</text></dialog:Utterance>
