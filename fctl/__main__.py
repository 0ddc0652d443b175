from fctl.cli import main

raise SystemExit(main())
