"""``python -m pneumatic_gym.readme_table [README.md]``: print or rewrite the README's parameter table."""
import sys

from .params import parameter_table_markdown, update_readme

if __name__ == "__main__":
    if len(sys.argv) > 1:
        update_readme(sys.argv[1])
    else:
        print(parameter_table_markdown())
