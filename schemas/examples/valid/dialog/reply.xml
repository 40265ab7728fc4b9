<dialog:Reply xmlns:dialog="urn:hri:dialog:1" stamp="12.75" seq="4" source="dialog" corr="cli-1" act="ask"><text>Which cup do you mean, the left one or the right one?</text></dialog:Reply>
