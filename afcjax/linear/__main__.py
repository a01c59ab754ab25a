"""`python -m afcjax.linear [FILE | --controller ...]`: the linear report (afcjax.reports.linear_report).
The analysis lives in the package and the report imports it, never the other way round."""
from afcjax import cli
from afcjax.reports import linear_report

cli.run(linear_report.main)
