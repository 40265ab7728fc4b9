<!-- expect: invalid: minInclusive -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="-0.001" seq="1" source="cli" id="a"><text>hello</text></dialog:Utterance>
