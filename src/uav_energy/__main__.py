from uav_energy.cli import main

raise SystemExit(main())
