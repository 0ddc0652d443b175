"""The built-in sensors, one module each, registered with ``fctl.registry.sensors.register_sensor``
exactly as a user's sensor is (the registry imports every module here on first use)."""
