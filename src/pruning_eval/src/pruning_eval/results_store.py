"""Campaign results on disk: atomic writes and resumption.

Each finished trial is one JSON file results/<run>/trials/trial_NNN.json, written to a
temporary file and renamed, so a crash never leaves a half-written result. A campaign that
is started again skips the trials whose result file exists.
"""
import json
import os
import tempfile


def write_atomically(path, text):
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    handle, temporary = tempfile.mkstemp(dir=directory, prefix=".tmp-",
                                         suffix=os.path.basename(path))
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
            stream.flush()
            os.fsync(stream.fileno())
        os.replace(temporary, path)
    except BaseException:
        if os.path.exists(temporary):
            os.unlink(temporary)
        raise


class ResultsStore:
    """results/<run>/: trial JSON files and bags (report.write_report makes report/)."""

    def __init__(self, run_dir):
        self.run_dir = os.path.abspath(run_dir)
        self.trials_dir = os.path.join(self.run_dir, "trials")
        self.bags_dir = os.path.join(self.run_dir, "bags")
        for directory in (self.trials_dir, self.bags_dir):
            os.makedirs(directory, exist_ok=True)

    def trial_path(self, index):
        return os.path.join(self.trials_dir, "trial_%03d.json" % index)

    def bag_path(self, index):
        return os.path.join(self.bags_dir, "trial_%03d.bag" % index)

    def is_done(self, index):
        return os.path.exists(self.trial_path(index))

    def save_trial(self, index, result):
        write_atomically(self.trial_path(index),
                         json.dumps(result, indent=2, sort_keys=True) + "\n")

    def load_trials(self):
        results = []
        for name in sorted(os.listdir(self.trials_dir)):
            if name.startswith("trial_") and name.endswith(".json"):
                with open(os.path.join(self.trials_dir, name)) as stream:
                    results.append(json.load(stream))
        return results
