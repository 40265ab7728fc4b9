<!-- expect: invalid: not a valid value of the atomic type 'xs:unsignedLong' -->
<dialog:Utterance xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="18446744073709551616" source="c" id="a"><text>x</text></dialog:Utterance>
