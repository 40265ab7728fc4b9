<!-- expect: invalid: The attribute 'id' is required but missing -->
<sensors:CameraCommand xmlns:sensors="urn:hri:sensors:1" stamp="1797000101.2" seq="17" source="oas" pan="0.35" tilt="-0.12"/>
