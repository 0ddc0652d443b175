"""The built-in guard events, one module each, registered exactly as a user's event is.

``fctl.registry.events`` imports every module of this package on first use, so a new built-in
event is one new file here. See ``fctl.registry.events`` for what a registration declares.
"""
