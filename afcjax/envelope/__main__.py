"""`python -m afcjax.envelope`: the envelope figure and its CSV (afcjax.reports.envelope_report).
The computation lives in the package and the report imports it, never the other way round."""
import sys

from afcjax.reports import envelope_report

sys.exit(envelope_report.main())
