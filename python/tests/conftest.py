import pathlib
import sys

# reference_model.py sits beside the tests; examples are imported by path.
sys.path.insert(0, str(pathlib.Path(__file__).parent))
