# Kubernetes Indexed Job: ground-truth generation for one scenario spread over 16 pods.
# Each pod reads its shard index from JOB_COMPLETION_INDEX (set by Kubernetes for Indexed Jobs),
# writes its slice to the shared volume, and resumes its own slice if the pod is restarted.
# Afterwards, one `tomp merge --out /data/fixed /data/fixed-shard-*` joins the slices.
apiVersion: batch/v1
kind: Job
metadata:
  name: tomp-generate-fixed
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 32
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: generate
          # Built by deploy/build.sh (the Dockerfile at the repository root): `tomp` on the PATH,
          # the fixtures in /opt/tomp/fixtures. Replace it with your registry's name for the image
          # (IMAGE=registry.example.org/lab/tomp:0.2.0 PUSH=1 deploy/build.sh).
          image: tomp:0.2.0
          command: ["sh", "-c"]
          args:
            - tomp generate --scenario /opt/tomp/fixtures/scenarios/fixed.toml --shards 16
              --out "/data/fixed-shard-${JOB_COMPLETION_INDEX}"
          resources:
            requests: { cpu: "2", memory: 2Gi }
          volumeMounts:
            - { name: data, mountPath: /data }
      volumes:
        - name: data
          persistentVolumeClaim: { claimName: tomp-data }
