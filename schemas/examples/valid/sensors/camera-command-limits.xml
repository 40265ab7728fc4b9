<sensors:CameraCommand xmlns:sensors="urn:hri:sensors:1" stamp="1797000101.2" seq="18" source="oas" id="oas-18" pan="-3.141592653589793" tilt="1.5707963267948966"/>
