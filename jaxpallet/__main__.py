"""``python -m jaxpallet``: the Hydra app (see :mod:`jaxpallet.cli`)."""

from jaxpallet.cli import main

if __name__ == "__main__":
    main()
