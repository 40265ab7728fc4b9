<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="0" seq="0" source="c" id="1"><text>x</text></dialog:Utterance>
