"""`make bench`: run every bench/bench_*.py; each writes its table to bench/results/<name>.md."""
import subprocess
import sys
from pathlib import Path

here = Path(__file__).parent
failed = []
for script in sorted(here.glob("bench_*.py")):
    print(f"\n=== {script.name}", flush=True)
    if subprocess.call([sys.executable, str(script)], cwd=here) != 0:
        failed.append(script.name)
if failed:
    print(f"\nbenchmarks that failed: {failed}")
sys.exit(1 if failed else 0)
