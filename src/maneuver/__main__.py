from maneuver.cli import main

raise SystemExit(main())
