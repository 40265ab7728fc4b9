<!-- expect: hostile: DOCTYPE -->
<!DOCTYPE u [<!ENTITY xxe SYSTEM "file:///etc/passwd">]>
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="x" id="a"><text>&xxe;</text></dialog:Utterance>
