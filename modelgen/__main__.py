from modelgen.cli import main

raise SystemExit(main())
