try:
    from fctl.entry import main
except KeyboardInterrupt:  # landed while fctl.entry itself loaded, before its handler was set
    raise SystemExit("fctl: interrupted") from None

raise SystemExit(main())
