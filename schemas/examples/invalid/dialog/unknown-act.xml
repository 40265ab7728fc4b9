<!-- expect: invalid: enumeration -->
<dialog:Reply xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="dialog" corr="a" act="shout"><text>HELLO</text></dialog:Reply>
