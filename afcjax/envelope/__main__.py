"""`python -m afcjax.envelope`: the envelope figure and its CSV (afcjax.reports.envelope_report).
The computation lives in the package and the report imports it, never the other way round."""
from afcjax import cli
from afcjax.reports import envelope_report

cli.run(envelope_report.main)
