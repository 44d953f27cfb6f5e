"""The pages of docs/results/, one module each, run by ``scripts/make_results.py``: each module's
``make(context)`` measures with the current code and writes its page (common.Context)."""
