import sys
from pathlib import Path

# trace_model.py, the independent reference implementation, lives beside the tests that use it
sys.path.insert(0, str(Path(__file__).parent))
