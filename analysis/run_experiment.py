"""Run one of the paper's experiments in simulation: the same as `factr experiment` (see factr_api/experiment.py).

    python analysis/run_experiment.py examples/experiment_pivot.yaml --preset cpu
"""

import sys

from factr_api.experiment import main

if __name__ == "__main__":
    sys.exit(main())
