"""``python -m jaxpallet``: the Hydra app (see :mod:`jaxpallet.app`)."""

from jaxpallet.app import main

if __name__ == "__main__":
    main()
