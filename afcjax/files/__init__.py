"""The file language: sweep, tune and front files read and validated (errors name the file, the
key and what is allowed), their scenario spaces, the JSON Schemas and the parameter reference.
Nothing runs or is written here, apart from io's atomic writes."""
