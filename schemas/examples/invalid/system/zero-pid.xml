<!-- expect: invalid: is not a valid value of the atomic type 'xs:positiveInteger' -->
<system:ServiceStatus xmlns:system="urn:hri:system:1" stamp="1" seq="1" source="supervisor" name="a" state="ready" pid="0" restarts="0" since="1"/>
