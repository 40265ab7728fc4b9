<!-- expect: hostile: processing instructions -->
<?xml-stylesheet type="text/xsl" href="http://example.invalid/steal.xsl"?>
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="x" id="a"><text>hello</text></dialog:Utterance>
