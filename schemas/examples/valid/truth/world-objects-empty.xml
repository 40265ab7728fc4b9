<truth:WorldObjects xmlns:truth="urn:hri:truth:1" stamp="0" seq="0" source="sensors" frame="world"/>
