<!-- expect: unknown: no message type <Utterance> in namespace 'urn:hri:dialog:0' -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:0" stamp="1" seq="1" source="cli" id="a"><text>hello</text></dialog:Utterance>
