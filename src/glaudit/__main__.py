from glaudit.cli import main

raise SystemExit(main())
