<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="12.5" seq="1" source="cli" id="cli-1" user="Anna"><text>This is my blue cup</text></dialog:Utterance>
