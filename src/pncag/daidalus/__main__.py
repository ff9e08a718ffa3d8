"""``python -m pncag.daidalus``: find or build DAIDALUS's jar and print its path."""

from .build import main

raise SystemExit(main())
