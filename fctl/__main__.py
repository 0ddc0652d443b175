from fctl.entry import main

raise SystemExit(main())
