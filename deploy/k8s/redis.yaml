# deploy/k8s/redis.yaml - a single Redis for the store: StatefulSet with a
# persistent volume (AOF), and the Service `redis` the ConfigMap points at.
#
# Managed Redis instead (ElastiCache, Memorystore, Azure Cache...): leave
# this file out of kustomization.yaml, set UNDERSTORY_STORE in
# configmap.yaml to redis://HOST:PORT/DB and the password in the Secret
# `understory-redis`. Requirements: a single primary (not Redis Cluster: the
# put script touches three keys), Lua scripting (EVAL) allowed,
# maxmemory-policy noeviction (an evicted map would vanish), plain TCP on a
# private network (the hiredis backend has no TLS).
apiVersion: v1
kind: Service
metadata:
  name: redis
  labels:
    app.kubernetes.io/name: redis
    app.kubernetes.io/component: store
spec:
  # Headless: the StatefulSet's stable name redis-0.redis; `redis` resolves
  # to the pod.
  clusterIP: None
  selector:
    app.kubernetes.io/name: redis
    app.kubernetes.io/component: store
  ports:
    - name: redis
      port: 6379
      targetPort: redis
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: redis
  labels:
    app.kubernetes.io/name: redis
    app.kubernetes.io/component: store
spec:
  serviceName: redis
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: redis
      app.kubernetes.io/component: store
  template:
    metadata:
      labels:
        app.kubernetes.io/name: redis
        app.kubernetes.io/component: store
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 999
        runAsGroup: 999
        fsGroup: 999
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: redis
          image: redis:7-bookworm
          args:
            - --appendonly
            - "yes"
            - --maxmemory
            - 1536mb
            - --maxmemory-policy
            - noeviction
          ports:
            - name: redis
              containerPort: 6379
          livenessProbe:
            exec:
              command: ["redis-cli", "ping"]
            periodSeconds: 10
            timeoutSeconds: 3
          readinessProbe:
            exec:
              command: ["redis-cli", "ping"]
            periodSeconds: 5
            timeoutSeconds: 2
          resources:
            requests:
              cpu: 250m
              memory: 1Gi
            limits:
              cpu: "1"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
