<!-- expect: invalid: pattern -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="aaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaaa" id="a"><text>x</text></dialog:Utterance>
