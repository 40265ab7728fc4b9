<!-- expect: invalid: The attribute 'corr' is required but missing -->
<dialog:Reply xmlns:dialog="urn:hri:dialog:1" stamp="1" seq="1" source="dialog" act="inform"><text>OK</text></dialog:Reply>
