<sensors:CameraCommand xmlns:sensors="urn:hri:sensors:1" stamp="1797000101.2" seq="17" source="oas" id="oas-17" pan="0.35" tilt="-0.12" zoom="1.5" speed="0.8"/>
