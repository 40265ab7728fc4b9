<!-- expect: malformed: Entity 'nbsp' not defined -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="x" id="a"><text>a&nbsp;b</text></dialog:Utterance>
