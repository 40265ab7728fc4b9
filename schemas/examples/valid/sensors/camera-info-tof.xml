<sensors:CameraInfo xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.52" seq="3012" source="sensors" frame="tof" width="160" height="124" fx="148.3" fy="148.3" cx="79.5" cy="61.5"/>
