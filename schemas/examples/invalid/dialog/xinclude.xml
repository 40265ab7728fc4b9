<!-- expect: hostile: XInclude -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" xmlns:xi="http://www.w3.org/2001/XInclude" stamp="1" seq="1" source="x" id="a"><text><xi:include href="file:///etc/passwd" parse="text"/></text></dialog:Utterance>
