<system:SystemState xmlns:system="urn:hri:system:1" stamp="1797000100.5" seq="12" source="supervisor" robot="biron" host="biron-pc" phase="running" router="tcp/127.0.0.1:7447">
  <service name="supervisor" state="ready" pid="4242" restarts="0" started="1797000000" since="1797000000"/>
  <service name="router" state="ready" pid="4242" restarts="0" started="1797000000" since="1797000000"/>
  <service name="sensors" state="ready" pid="4250" restarts="1" started="1797000050.5" since="1797000051" exit_code="-9"/>
  <service name="fusion" state="failed" restarts="5" since="1797000090" exit_code="1" reason="exited with code 1; 6 crashes within 30 s"/>
</system:SystemState>
