<!-- expect: malformed: not well-formed -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="x" id="a"><text>This is my
